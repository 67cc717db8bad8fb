"""Deprecated (one release): moved to :mod:`planner.closed_loop` (the study of a given reference)
and :mod:`planner.robustness` (plan, then study: the old ``run_study(problem)``)."""

import importlib
import warnings

DEPRECATED_SHIM = "planner.closed_loop.study"
warnings.warn(
    "planner.study moved to planner.closed_loop (and planner.robustness.robustness)",
    DeprecationWarning,
    stacklevel=2,
)
_RENAMED = {
    "run_study": ("planner.robustness", "robustness"),
    "plan_for_study": ("planner.planning", "plan_reference"),
    "cases_for": ("planner.closed_loop", "cases_for"),
    "make_controller": ("planner.closed_loop", "make_controller"),
    "Case": ("planner.closed_loop", "Case"),
}


def __getattr__(name: str):
    module, target = _RENAMED.get(name, (DEPRECATED_SHIM, name))
    return getattr(importlib.import_module(module), target)
