"""planner: optimal-control trajectory planning for underactuated manipulators.

Pinocchio computes the dynamics of any URDF, CasADi turns them into direct-collocation and NMPC
problems, and an independent Pinocchio plant verifies the results in closed loop.

    import planner
    problem = planner.Problem.from_yaml("problems/spong_acrobot_min_time.yaml")
    result = planner.plan(problem)          # a verified planner.Trajectory in result.trajectory
"""

from . import robots  # noqa: E402
from ._version import __version__
from .errors import (  # noqa: E402
    InputError,
    PlannerError,
    PlanningError,
    ProblemError,
    RobotError,
    SimulationError,
    SolveError,
)
from .planning import PlanResult, plan  # noqa: E402
from .problem import Problem  # noqa: E402
from .robot import JointProperties, Robot  # noqa: E402
from .trajectory import Trajectory  # noqa: E402

__all__ = [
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
    "plan",
    "robots",
]
