"""Deprecated (one release): moved to :mod:`planner.methods.motion_constraints`."""

import importlib
import warnings

DEPRECATED_SHIM = "planner.methods.motion_constraints"
warnings.warn(
    "planner.constraints moved to planner.methods.motion_constraints", DeprecationWarning, stacklevel=2
)


def __getattr__(name: str):
    return getattr(importlib.import_module(DEPRECATED_SHIM), name)
