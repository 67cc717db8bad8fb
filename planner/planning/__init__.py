"""Planning: from a Problem to a verified Trajectory (build -> guesses -> candidates -> refine ->
verify), and the planners built on the same steps."""

from .candidates import Candidate
from .continuation import continuation_schedule
from .pipeline import plan
from .reference import plan_reference, with_torque_fraction
from .result import PlanResult
from .smooth import SmoothPlan, smooth_rest_to_rest
from .steps import Planned, make_trajectory, refine_mesh, refine_verify, solve_refine_verify

__all__ = [
    "Candidate",
    "PlanResult",
    "Planned",
    "SmoothPlan",
    "continuation_schedule",
    "make_trajectory",
    "plan",
    "plan_reference",
    "refine_mesh",
    "refine_verify",
    "smooth_rest_to_rest",
    "solve_refine_verify",
    "with_torque_fraction",
]
